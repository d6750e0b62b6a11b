# ctest's find_package test (plain build): installs this build into a scratch prefix, builds
# examples/segment_image against it with find_package(ir_terrain_core), renders one simulator
# frame and segments it with a shipped model. Fails on any step, or when no PNG is written.
# Run with -DBUILD_DIR=... -DSOURCE_DIR=... -DCLI=<ir_terrain> -DWORK=<scratch folder>; a cross
# build adds -DTOOLCHAIN_FILE=... and -DEMULATOR="<command line>" (its programs run through it).
file(REMOVE_RECURSE "${WORK}")
separate_arguments(emulator UNIX_COMMAND "${EMULATOR}")
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}")
  endif()
endfunction()
run(${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${WORK}/prefix")
set(configure -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release)
if(TOOLCHAIN_FILE)
  # A cross toolchain searches its sysroot only: name the installed package config directly.
  file(GLOB_RECURSE config "${WORK}/prefix/*/ir_terrain_coreConfig.cmake")
  if(NOT config)
    message(FATAL_ERROR "no ir_terrain_coreConfig.cmake installed under ${WORK}/prefix")
  endif()
  get_filename_component(config_dir "${config}" DIRECTORY)
  list(APPEND configure -DCMAKE_TOOLCHAIN_FILE=${TOOLCHAIN_FILE} -Dir_terrain_core_DIR=${config_dir})
endif()
run(${CMAKE_COMMAND} -S "${SOURCE_DIR}/examples/segment_image" -B "${WORK}/example" ${configure})
run(${CMAKE_COMMAND} --build "${WORK}/example")
run(${emulator} "${CLI}" simulate --frames 1 --train 0 --test 1 --guard 0 --out "${WORK}/drive")
run(${emulator} "${WORK}/example/segment_image" "${WORK}/prefix/share/ir_terrain/models/mlp-lm.yml"
    "${WORK}/drive/images/000000.png" "${WORK}/overlay.png")
if(NOT EXISTS "${WORK}/overlay.png")
  message(FATAL_ERROR "segment_image wrote no ${WORK}/overlay.png")
endif()
