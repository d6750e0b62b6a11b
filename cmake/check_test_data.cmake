# cmake -DFILES="a|b|..." -P check_test_data.cmake: fails naming the first missing test bag (a
# build with IR_TERRAIN_TEST_DATA_FROM reads another build's test data).
string(REPLACE "|" ";" FILES "${FILES}")
foreach(file ${FILES})
  if(NOT EXISTS "${file}")
    message(FATAL_ERROR "test data missing: ${file}\n"
      "It is rendered by the build that IR_TERRAIN_TEST_DATA_FROM names (scripts/test --sanitize "
      "builds it: make -C .ws/build ir_terrain_test_data).")
  endif()
endforeach()
