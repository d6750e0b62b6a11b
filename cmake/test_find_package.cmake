# ctest's find_package test (plain build): installs this build into a scratch prefix, builds
# examples/segment_image against it with find_package(ir_terrain_core), renders one simulator
# frame and segments it with a shipped model. Fails on any step, or when no PNG is written.
# Run with -DBUILD_DIR=... -DSOURCE_DIR=... -DCLI=<ir_terrain> -DWORK=<scratch folder>.
file(REMOVE_RECURSE "${WORK}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}")
  endif()
endfunction()
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK}/prefix")
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/examples/segment_image" -B "${WORK}/example"
    -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release)
run(${CMAKE_COMMAND} --build "${WORK}/example")
run("${CLI}" simulate --frames 1 --train 0 --test 1 --guard 0 --out "${WORK}/drive")
run("${WORK}/example/segment_image" "${WORK}/prefix/share/ir_terrain/models/mlp-lm.yml"
    "${WORK}/drive/images/000000.png" "${WORK}/overlay.png")
if(NOT EXISTS "${WORK}/overlay.png")
  message(FATAL_ERROR "segment_image wrote no ${WORK}/overlay.png")
endif()
