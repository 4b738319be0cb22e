# Installs the client component of BUILD_DIR into a scratch prefix, builds the consumer
# project against it and runs it (ctest: client_package_consumer).
set(work ${BUILD_DIR}/client_consumer)
file(REMOVE_RECURSE ${work})
foreach(step
    "${CMAKE_COMMAND};--install;${BUILD_DIR};--component;client;--prefix;${work}/prefix"
    "${CMAKE_COMMAND};-S;${SOURCE_DIR};-B;${work}/build;-DCMAKE_PREFIX_PATH=${work}/prefix;-DCMAKE_BUILD_TYPE=Release"
    "${CMAKE_COMMAND};--build;${work}/build"
    "${work}/build/consumer")
  execute_process(COMMAND ${step} RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "step failed (${result}): ${step}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endforeach()
