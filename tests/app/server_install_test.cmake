# Installs the server component of BUILD_DIR into a scratch prefix and runs the installed
# flatland-server from a folder outside the source tree, with no FLATLAND_HOME: it must find
# its configuration, worlds and robot profile in <prefix>/share/flatland (ctest:
# server_install).
set(work ${BUILD_DIR}/server_install)
file(REMOVE_RECURSE ${work})
file(MAKE_DIRECTORY ${work}/elsewhere)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --component server
                        --prefix ${work}/prefix
                RESULT_VARIABLE result OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "install failed (${result}): ${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=FLATLAND_HOME
                        ${work}/prefix/bin/flatland-server --headless --source synthetic:flat
                        --max-frames 3 --save-map map.flmap
                WORKING_DIRECTORY ${work}/elsewhere
                RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "the installed server failed (${result}):\n${out}\n${err}")
endif()
string(FIND "${err}" "config ${work}/prefix/share/flatland/config/default.yaml" found)
if(found EQUAL -1)
  message(FATAL_ERROR "the installed server did not read its installed configuration:\n${err}")
endif()
if(NOT EXISTS ${work}/elsewhere/map.flmap)
  message(FATAL_ERROR "the installed server wrote no map")
endif()
message(STATUS "the installed server ran from ${work}/elsewhere")
