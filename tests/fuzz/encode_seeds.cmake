# Encodes every text-format seed of protobuf MESSAGE (SEEDS/*.txtpb) into OUT/NAME.bin with protoc.
file(GLOB texts ${SEEDS}/*.txtpb)
foreach(text ${texts})
  get_filename_component(name ${text} NAME_WE)
  execute_process(COMMAND ${PROTOC} -I ${PROTO_DIR} --encode=${MESSAGE}
                          flatland/v1/flatland.proto
                  INPUT_FILE ${text} OUTPUT_FILE ${OUT}/${name}.bin RESULT_VARIABLE failed)
  if(failed)
    message(FATAL_ERROR "protoc could not encode ${text}")
  endif()
endforeach()
