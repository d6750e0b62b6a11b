cmake_minimum_required(VERSION 3.16)
project(ir_terrain VERSION 0.1.0 LANGUAGES CXX)
# scripts/ (setup, build, test, demo) and ir_terrain_bench are developer's tools that read the
# source tree; they are not part of the installed package.
#catkin_lint: ignore uninstalled_script uninstalled_target

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)

# Sanitizer build (scripts/test --sanitize): AddressSanitizer and UndefinedBehaviorSanitizer in
# every target; undefined behaviour aborts, so that the test that meets it fails.
option(IR_TERRAIN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(IR_TERRAIN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# libFuzzer targets (scripts/test --fuzz): clang only. Every target gets the fuzzer's coverage
# instrumentation and the sanitizers, so that the fuzzer sees into the core library.
option(IR_TERRAIN_FUZZ "Build the libFuzzer targets of test/fuzz (needs clang)" OFF)
if(IR_TERRAIN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "IR_TERRAIN_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++), not "
      "${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Unity builds (-DCMAKE_UNITY_BUILD=ON, CMake's own switch): scripts/test builds the sanitizer and
# the arm64 trees so, which nobody edits and rebuilds, and the Release tree in CI
# (IR_TERRAIN_UNITY_BUILD=1), for a third less compile time (doc/benchmarks.md, "Test and CI run
# times"). Helpers local to a file must then have names of
# their own within its library: two files' anonymous namespaces share one translation unit.

# Precompiled headers: the standard library's, OpenCV's and Eigen's headers take 2-3 s to parse
# in each of some 120 translation units (doc/benchmarks.md, "Test and CI run times"). Each target
# precompiles them once. OFF compiles every file from its own includes alone: the fuzz build
# (the core and offline libraries, scripts/test --fuzz) does, so that a missing include fails.
option(IR_TERRAIN_PRECOMPILED_HEADERS "Precompile the third-party headers most files include" ON)
set(IR_TERRAIN_PRECOMPILED <algorithm> <cmath> <functional> <map> <memory> <sstream> <string>
  <vector> <Eigen/Core> <opencv2/core.hpp> <opencv2/imgproc.hpp>)
# ir_terrain_precompile_headers(target [more headers...])
function(ir_terrain_precompile_headers target)
  if(IR_TERRAIN_PRECOMPILED_HEADERS)
    target_precompile_headers(${target} PRIVATE ${IR_TERRAIN_PRECOMPILED} ${ARGN})
  endif()
endfunction()

# ROS is optional. Inside a catkin workspace (catkin_make, catkin build) the package builds its
# ROS layer (nodelet, messages, bag tools, rostests); a plain `cmake -S . -B build` builds the core
# libraries, the `ir_terrain` program, the benchmarks and the core gtests (ctest) with only OpenCV,
# Eigen, zlib and googletest, and installs a CMake package, find_package(ir_terrain_core).
if(DEFINED CATKIN_DEVEL_PREFIX OR DEFINED CATKIN_TOPLEVEL)
  set(IR_TERRAIN_ROS_DEFAULT ON)
else()
  set(IR_TERRAIN_ROS_DEFAULT OFF)
endif()
option(IR_TERRAIN_WITH_ROS "Build the ROS layer (needs catkin and the ROS packages)"
  ${IR_TERRAIN_ROS_DEFAULT})

if(IR_TERRAIN_WITH_ROS)
  set(IR_TERRAIN_CATKIN_DEPS
    roscpp nodelet pluginlib image_transport rosbag cv_bridge sensor_msgs std_msgs geometry_msgs
    nav_msgs tf2 tf2_msgs tf2_ros tf2_eigen diagnostic_updater dynamic_reconfigure message_filters
    std_srvs image_geometry)
  find_package(catkin REQUIRED COMPONENTS ${IR_TERRAIN_CATKIN_DEPS} message_generation)
endif()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
find_package(Eigen3 REQUIRED)
find_package(ZLIB REQUIRED)

if(IR_TERRAIN_WITH_ROS)
  add_message_files(FILES TerrainFeature.msg TerrainFeatures.msg TerrainStatus.msg)
  generate_messages(DEPENDENCIES std_msgs)
  generate_dynamic_reconfigure_options(cfg/Terrain.cfg)

  catkin_package(
    INCLUDE_DIRS include
    LIBRARIES ir_terrain_core ir_terrain_offline ir_terrain_ros
    CATKIN_DEPENDS ${IR_TERRAIN_CATKIN_DEPS} message_runtime
    DEPENDS OpenCV EIGEN3)
  set(IR_TERRAIN_LIB_DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  set(IR_TERRAIN_BIN_DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  set(IR_TERRAIN_GLOBAL_BIN_DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
  set(IR_TERRAIN_INCLUDE_DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
else()
  # catkin_lint reads both branches of an if() it cannot decide: the plain build's are not its.
  #catkin_lint: skip
  include(GNUInstallDirs)
  set(IR_TERRAIN_LIB_DESTINATION ${CMAKE_INSTALL_LIBDIR})
  set(IR_TERRAIN_BIN_DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(IR_TERRAIN_GLOBAL_BIN_DESTINATION ${CMAKE_INSTALL_BINDIR})
  set(IR_TERRAIN_INCLUDE_DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()

# --- Runtime core: what a frame needs (features, classifiers and model files, segmentation,
# tracking and pose, the frame pipeline, label pictures). OpenCV and Eigen only; the nodelet
# links this alone. Headers: include/ir_terrain/ except offline/ and ros/.
add_library(ir_terrain_core
  src/core/common/camera_intrinsics.cpp
  src/core/common/parameter_checks.cpp
  src/core/common/simd_level.cpp
  src/core/common/class_set.cpp
  src/core/common/class_set_file.cpp
  src/core/common/yaml_text_check.cpp
  src/core/features/integral_image.cpp
  src/core/features/fast_hessian.cpp
  src/core/features/fast_hessian_kernels_baseline.cpp
  src/core/features/grid_selection.cpp
  src/core/features/usurf_descriptor.cpp
  src/core/features/usurf_descriptor_kernels_baseline.cpp
  src/core/features/usurf.cpp
  src/core/learning/descriptor_index.cpp
  src/core/learning/pruned_prototype_search.cpp
  src/core/learning/pruned_prototype_search_kernels_baseline.cpp
  src/core/learning/nearest_neighbor_classifier.cpp
  src/core/learning/mlp.cpp
  src/core/learning/mlp_classifier.cpp
  src/core/learning/model_file_text.cpp
  src/core/learning/terrain_model.cpp
  src/core/learning/terrain_classifier.cpp
  src/core/segmentation/membership_segmenter.cpp
  src/core/pipeline/gain_control.cpp
  src/core/pipeline/terrain_pipeline.cpp
  src/core/tracking/camera_mounting.cpp
  src/core/tracking/feature_matcher.cpp
  src/core/tracking/filter_checks.cpp
  src/core/tracking/ground_level.cpp
  src/core/tracking/position_filter.cpp
  src/core/tracking/orientation_filter.cpp
  src/core/tracking/pose_filter.cpp
  src/core/tracking/relative_pose.cpp
  src/core/tracking/terrain_tracker.cpp
  src/core/visualization/label_overlay.cpp
)
# OpenCV's imported targets carry their include directories.
target_include_directories(ir_terrain_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(ir_terrain_core PUBLIC ${OpenCV_LIBS} Eigen3::Eigen PRIVATE ZLIB::ZLIB)
set_target_properties(ir_terrain_core PROPERTIES EXPORT_NAME core)
ir_terrain_precompile_headers(ir_terrain_core)
# Vector kernels (include/ir_terrain/common/simd_level.h): each *_kernels_baseline.cpp is built
# for the target's baseline (SSE2, NEON); on x86-64 its *_kernels_avx2.cpp twin is built with
# AVX2 and FMA and picked at run time. The detector's kernels are built without FMA contraction:
# their responses are then the same at every level and on every target.
set(IR_TERRAIN_KERNEL_UNITS features/fast_hessian_kernels features/usurf_descriptor_kernels
  learning/pruned_prototype_search_kernels)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  foreach(unit ${IR_TERRAIN_KERNEL_UNITS})
    target_sources(ir_terrain_core PRIVATE src/core/${unit}_avx2.cpp)
    set_property(SOURCE src/core/${unit}_avx2.cpp APPEND PROPERTY COMPILE_OPTIONS -mavx2 -mfma)
    set_property(SOURCE src/core/${unit}_avx2.cpp APPEND PROPERTY COMPILE_DEFINITIONS
      IR_TERRAIN_SIMD_AVX2)
  endforeach()
  target_compile_definitions(ir_terrain_core PRIVATE IR_TERRAIN_AVX2_KERNELS)
endif()
# OpenCV 4.2 (ROS Noetic) has no USAC and no cv::SIFT: the code checks the version
# (include/ir_terrain/common/opencv_support.h); this forces those fallbacks on a newer OpenCV, so
# that they are compiled and tested (scripts/test --arm64 does). PUBLIC: every user of the core
# sees the same.
option(IR_TERRAIN_OPENCV_FALLBACKS "Use the fallbacks for OpenCV < 4.5 (RANSAC for USAC, no SIFT)"
  OFF)
if(IR_TERRAIN_OPENCV_FALLBACKS)
  target_compile_definitions(ir_terrain_core PUBLIC IR_TERRAIN_FORCE_OPENCV_FALLBACKS)
endif()
# Their first include sets up OpenCV's intrinsics for their level (src/core/common/simd_mode.h):
# nothing of OpenCV may come before it, neither a precompiled header nor, in a unity build,
# another source.
foreach(unit ${IR_TERRAIN_KERNEL_UNITS})
  set_source_files_properties(src/core/${unit}_baseline.cpp src/core/${unit}_avx2.cpp PROPERTIES
    SKIP_PRECOMPILE_HEADERS ON SKIP_UNITY_BUILD_INCLUSION ON)
endforeach()
# In a unity source GCC takes the detector's anonymous namespace for a header's and warns
# (-Wsubobject-linkage) about the lambdas that use it.
set_source_files_properties(src/core/features/fast_hessian.cpp PROPERTIES
  SKIP_UNITY_BUILD_INCLUSION ON)
set_property(SOURCE src/core/features/fast_hessian_kernels_baseline.cpp
  src/core/features/fast_hessian_kernels_avx2.cpp APPEND PROPERTY COMPILE_OPTIONS
  -ffp-contract=off)

# --- Offline: what the tools need around it (datasets, the simulator, training, evaluation,
# contact sheets). Headers: include/ir_terrain/offline/.
add_library(ir_terrain_offline
  src/offline/dataset/dataset.cpp
  src/offline/simulation/procedural_noise.cpp
  src/offline/simulation/terrain_world.cpp
  src/offline/simulation/drive_trajectory.cpp
  src/offline/simulation/image_texture.cpp
  src/offline/simulation/ir_appearance.cpp
  src/offline/simulation/sensor_model.cpp
  src/offline/simulation/ir_renderer.cpp
  src/offline/simulation/drive_simulation.cpp
  src/offline/training/training_set.cpp
  src/offline/training/condensing.cpp
  src/offline/training/mlp_training.cpp
  src/offline/training/rprop_trainer.cpp
  src/offline/training/levenberg_marquardt_trainer.cpp
  src/offline/training/classifier_training.cpp
  src/offline/training/class_separation.cpp
  src/offline/evaluation/confusion_matrix.cpp
  src/offline/evaluation/detector_evaluation.cpp
  src/offline/evaluation/segmentation_evaluation.cpp
  src/offline/evaluation/tracking_evaluation.cpp
  src/offline/visualization/contact_sheet.cpp
)
target_link_libraries(ir_terrain_offline PUBLIC ir_terrain_core)
set_target_properties(ir_terrain_offline PROPERTIES EXPORT_NAME offline)
ir_terrain_precompile_headers(ir_terrain_offline)
# LabelMe's JSON files (`ir_terrain labels import`, `prelabel`) with nlohmann-json (Debian's
# nlohmann-json3-dev, header-only) where it is found; a build without it says so, and installs
# no header of it. Its headers only: nothing of it for the installed package's users to find.
find_package(nlohmann_json 3 QUIET)
set(IR_TERRAIN_LABELME_HEADERS PATTERN label_polygons.h EXCLUDE PATTERN labelme_*.h EXCLUDE)
if(nlohmann_json_FOUND)
  target_sources(ir_terrain_offline PRIVATE src/offline/dataset/label_polygons.cpp
    src/offline/dataset/labelme_file.cpp src/offline/dataset/labelme_import.cpp)
  target_include_directories(ir_terrain_offline SYSTEM PRIVATE
    $<TARGET_PROPERTY:nlohmann_json::nlohmann_json,INTERFACE_INCLUDE_DIRECTORIES>)
  list(APPEND IR_TERRAIN_OFFLINE_TEST_SOURCES test/offline/dataset/test_labelme.cpp)
  set(IR_TERRAIN_LABELME_HEADERS "")
endif()

if(IR_TERRAIN_WITH_ROS)
  # --- ROS layer: message conversion, bag I/O ---------------------------------------------
  add_library(ir_terrain_ros
    src/ros/camera_info_conversion.cpp
    src/ros/drive_bag_writer.cpp
    src/ros/image_conversion.cpp
    src/ros/problem_throttle.cpp
  )
  target_include_directories(ir_terrain_ros PUBLIC include)
  target_include_directories(ir_terrain_ros SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_ros PUBLIC ir_terrain_core ${catkin_LIBRARIES})
  ir_terrain_precompile_headers(ir_terrain_ros <ros/ros.h> <sensor_msgs/Image.h>)
  # The nodelet's messages from a processed frame (the package's own message types).
  add_library(ir_terrain_messages STATIC src/ros/terrain_messages.cpp)
  set_target_properties(ir_terrain_messages PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(ir_terrain_messages SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_messages PUBLIC ir_terrain_ros)
  add_dependencies(ir_terrain_messages ${PROJECT_NAME}_generate_messages_cpp)

  # The nodelet (plugin library, see nodelet_plugins.xml) and a node that loads it.
  add_library(ir_terrain_nodelet src/ros/terrain_nodelet.cpp)
  target_include_directories(ir_terrain_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_nodelet PUBLIC ir_terrain_ros PRIVATE ir_terrain_messages)
  add_dependencies(ir_terrain_nodelet ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
  add_executable(ir_terrain_node src/ros/ir_terrain_node.cpp)
  target_include_directories(ir_terrain_node PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_node PRIVATE ${catkin_LIBRARIES})
  add_executable(ir_terrain_bag_montage src/ros/bag_montage.cpp)
  target_include_directories(ir_terrain_bag_montage SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_bag_montage PRIVATE ir_terrain_ros ir_terrain_offline)
  # Bag to dataset folder (`ir_terrain export`): the ROS layer and the offline library's dataset
  # writer, apart from ir_terrain_ros so that the nodelet does not link the offline library.
  add_library(ir_terrain_bag_export STATIC src/ros/bag_export.cpp)
  set_target_properties(ir_terrain_bag_export PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(ir_terrain_bag_export SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_bag_export PUBLIC ir_terrain_ros ir_terrain_offline)
  add_executable(ir_terrain_bag_edit src/ros/bag_edit.cpp)
  target_include_directories(ir_terrain_bag_edit SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_bag_edit PRIVATE ir_terrain_ros)
endif()

# --- Command-line tools on the core --------------------------------------------------------
add_executable(ir_terrain_cli
  src/tools/ir_terrain_main.cpp
  src/tools/argument_parser.cpp
  src/tools/progress_bar.cpp
  src/tools/feature_options.cpp
  src/tools/simulate_command.cpp
  src/tools/features_command.cpp
  src/tools/compare_command.cpp
  src/tools/train_command.cpp
  src/tools/analyze_command.cpp
  src/tools/evaluate_command.cpp
  src/tools/export_command.cpp
  src/tools/labels_command.cpp
)
set_target_properties(ir_terrain_cli PROPERTIES OUTPUT_NAME ir_terrain)
target_link_libraries(ir_terrain_cli PRIVATE ir_terrain_offline)
ir_terrain_precompile_headers(ir_terrain_cli)
if(nlohmann_json_FOUND)
  target_compile_definitions(ir_terrain_cli PRIVATE IR_TERRAIN_WITH_LABELME)
endif()
if(IR_TERRAIN_WITH_ROS)
  # `simulate --bag` writes rosbags, `export` reads them.
  target_link_libraries(ir_terrain_cli PRIVATE ir_terrain_ros ir_terrain_bag_export)
  target_compile_definitions(ir_terrain_cli PRIVATE IR_TERRAIN_WITH_ROSBAG)
endif()

# --- Install: catkin_make install gives a working package; a plain build installs the core
# libraries, headers, `ir_terrain` and the CMake package ir_terrain_core -----------------------
install(TARGETS ir_terrain_core ir_terrain_offline EXPORT ir_terrain_coreTargets
  ARCHIVE DESTINATION ${IR_TERRAIN_LIB_DESTINATION}
  LIBRARY DESTINATION ${IR_TERRAIN_LIB_DESTINATION}
  RUNTIME DESTINATION ${IR_TERRAIN_GLOBAL_BIN_DESTINATION}
  INCLUDES DESTINATION ${IR_TERRAIN_INCLUDE_DESTINATION})
install(TARGETS ir_terrain_cli RUNTIME DESTINATION ${IR_TERRAIN_BIN_DESTINATION})
install(DIRECTORY include/ir_terrain DESTINATION ${IR_TERRAIN_INCLUDE_DESTINATION}
  PATTERN ros EXCLUDE ${IR_TERRAIN_LABELME_HEADERS})
if(IR_TERRAIN_WITH_ROS)
  install(TARGETS ir_terrain_ros ir_terrain_nodelet
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
  install(TARGETS ir_terrain_node ir_terrain_bag_montage ir_terrain_bag_edit
    RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(DIRECTORY include/ir_terrain/ros DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
  install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
else()
  #catkin_lint: skip
  include(CMakePackageConfigHelpers)
  set(IR_TERRAIN_CMAKE_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ir_terrain_core)
  install(EXPORT ir_terrain_coreTargets NAMESPACE ir_terrain:: FILE ir_terrain_coreTargets.cmake
    DESTINATION ${IR_TERRAIN_CMAKE_DESTINATION})
  configure_package_config_file(cmake/ir_terrain_coreConfig.cmake.in
    ${PROJECT_BINARY_DIR}/ir_terrain_coreConfig.cmake INSTALL_DESTINATION ${IR_TERRAIN_CMAKE_DESTINATION}
    PATH_VARS CMAKE_INSTALL_DATADIR)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/ir_terrain_coreConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/ir_terrain_coreConfig.cmake
    ${PROJECT_BINARY_DIR}/ir_terrain_coreConfigVersion.cmake
    DESTINATION ${IR_TERRAIN_CMAKE_DESTINATION})
  install(DIRECTORY config/models DESTINATION ${CMAKE_INSTALL_DATADIR}/ir_terrain)
endif()

# --- Benchmarks (Google Benchmark): ir_terrain_bench, see doc/benchmarks.md ------------------
# Cost against image size and feature count, table and plot (doc/benchmarks.md).
add_executable(ir_terrain_scaling bench/pipeline_scaling.cpp)
target_link_libraries(ir_terrain_scaling PRIVATE ir_terrain_offline)
target_compile_definitions(ir_terrain_scaling PRIVATE IR_TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(IR_TERRAIN_WITH_ROS)
  # The nodelet's end-to-end latency (bench/latency.launch).
  add_executable(ir_terrain_latency_probe bench/latency_probe.cpp)
  target_include_directories(ir_terrain_latency_probe SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(ir_terrain_latency_probe PRIVATE ir_terrain_ros ir_terrain_offline)
  # Installed, to measure the latency on a rover's own board (README, "Latency").
  install(TARGETS ir_terrain_latency_probe RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(FILES bench/latency.launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/launch)
endif()
# Not in the sanitizer build: benchmarks measure the Release build.
find_package(benchmark QUIET)
if(benchmark_FOUND AND NOT IR_TERRAIN_SANITIZE)
  add_executable(ir_terrain_bench bench/ir_terrain_bench.cpp bench/bench_mlp.cpp
    bench/bench_terrain.cpp bench/bench_pipeline.cpp)
  target_link_libraries(ir_terrain_bench PRIVATE ir_terrain_offline benchmark::benchmark)
  ir_terrain_precompile_headers(ir_terrain_bench <benchmark/benchmark.h>)
  target_compile_definitions(ir_terrain_bench PRIVATE IR_TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Programs no sanitized test runs: built on request only in the sanitizer build (26 CPU-seconds
# of CI, doc/benchmarks.md "Test and CI run times"), which is never installed.
if(IR_TERRAIN_SANITIZE)
  set_target_properties(ir_terrain_scaling PROPERTIES EXCLUDE_FROM_ALL ON)
  if(IR_TERRAIN_WITH_ROS)
    set_target_properties(ir_terrain_latency_probe ir_terrain_bag_montage PROPERTIES
      EXCLUDE_FROM_ALL ON)
  endif()
endif()

# Study behind the descriptor's parameters (doc/benchmarks.md); built on request only.
add_executable(ir_terrain_descriptor_study EXCLUDE_FROM_ALL bench/descriptor_study.cpp)
target_link_libraries(ir_terrain_descriptor_study PRIVATE ir_terrain_offline)

# --- Fuzz targets (libFuzzer), see README.md (Tests) ---------------------------------------
if(IR_TERRAIN_FUZZ)
  set(IR_TERRAIN_FUZZERS model_loader dataset_reader image_to_labels)
  add_custom_target(ir_terrain_fuzzers)
  foreach(fuzzer ${IR_TERRAIN_FUZZERS})
    add_executable(ir_terrain_fuzz_${fuzzer} test/fuzz/fuzz_${fuzzer}.cpp)
    target_link_libraries(ir_terrain_fuzz_${fuzzer} PRIVATE ir_terrain_offline)
    target_link_options(ir_terrain_fuzz_${fuzzer} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(ir_terrain_fuzz_${fuzzer} PRIVATE
      IR_TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_dependencies(ir_terrain_fuzzers ir_terrain_fuzz_${fuzzer})
  endforeach()
endif()

# --- Core gtests: the same sources in both builds (catkin_add_gtest, or ctest) -------------
set(IR_TERRAIN_CORE_TEST_SOURCES
  test/core/common/test_camera_intrinsics.cpp
  test/core/common/test_class_set.cpp
  test/core/common/test_name_table.cpp
  test/core/common/test_simd_level.cpp
  test/core/features/test_integral_image.cpp
  test/core/features/test_fast_hessian.cpp
  test/core/features/test_fast_hessian_kernels.cpp
  test/core/features/test_feature_simd_levels.cpp
  test/core/features/test_grid_selection.cpp
  test/core/features/test_usurf_descriptor.cpp
  test/core/features/test_graffiti.cpp
  test/core/learning/test_nearest_neighbor.cpp
  test/core/learning/test_pruned_prototype_search.cpp
  test/core/learning/test_pruned_prototype_search_kernels.cpp
  test/core/learning/test_terrain_model.cpp
  test/core/learning/test_shipped_models.cpp
  test/core/segmentation/test_membership_segmenter.cpp
  test/core/pipeline/test_gain_control.cpp
  test/core/pipeline/test_distorted_drive.cpp
  test/core/pipeline/test_terrain_pipeline.cpp
  test/core/pipeline/test_terrain_pipeline_inputs.cpp
  test/core/tracking/test_camera_mounting.cpp
  test/core/tracking/test_feature_matcher.cpp
  test/core/tracking/test_ground_level.cpp
  test/core/tracking/test_pose_filters.cpp
  test/core/tracking/test_relative_pose.cpp
)
list(APPEND IR_TERRAIN_OFFLINE_TEST_SOURCES
  test/offline/simulation/test_simulation.cpp
  test/offline/dataset/test_dataset.cpp
  test/offline/evaluation/test_detector_evaluation.cpp
  test/offline/evaluation/test_tracking_evaluation.cpp
  test/offline/training/test_condensing.cpp
  test/offline/training/test_mlp.cpp
)
# Tests of the runtime core may use the simulator and the trainers to make their data.
# They may include the kernels' internal headers (src/core/...) to test every SIMD level.
function(ir_terrain_configure_gtest target)
  target_link_libraries(${target} ir_terrain_offline)
  ir_terrain_precompile_headers(${target} <gtest/gtest.h>)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${target} PRIVATE IR_TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

if(NOT IR_TERRAIN_WITH_ROS)
  include(CTest)
  if(BUILD_TESTING)
    find_package(GTest REQUIRED)
    include(GoogleTest)
    foreach(suite core offline)
      string(TOUPPER ${suite} SUITE)
      add_executable(ir_terrain_${suite}_tests test/gtest_main.cpp ${IR_TERRAIN_${SUITE}_TEST_SOURCES})
      target_link_libraries(ir_terrain_${suite}_tests GTest::gtest)
      ir_terrain_configure_gtest(ir_terrain_${suite}_tests)
      # Listed when ctest runs (not at build time), so that a cross build lists them under its
      # emulator only when it tests.
      gtest_discover_tests(ir_terrain_${suite}_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
    endforeach()
    # The vector code's tests once more with the baseline forced the way a user forces it:
    # where there is another level to force it from (x86-64's AVX2; arm64 has one).
    if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
      add_test(NAME SimdLevel.EnvironmentForcesBaseline COMMAND ${CMAKE_CROSSCOMPILING_EMULATOR}
        $<TARGET_FILE:ir_terrain_core_tests>
        --gtest_filter=SimdLevel.*:FeatureSimdLevels.*:PrunedPrototypeSearch.*:FastHessian.*)
      set_tests_properties(SimdLevel.EnvironmentForcesBaseline PROPERTIES
        ENVIRONMENT IR_TERRAIN_SIMD=baseline)
    endif()
    add_executable(ir_terrain_cli_tests test/gtest_main.cpp test/tools/test_cli.cpp)
    target_link_libraries(ir_terrain_cli_tests GTest::gtest)
    # The test starts the program itself: through the emulator in a cross build.
    string(JOIN " " IR_TERRAIN_EMULATOR ${CMAKE_CROSSCOMPILING_EMULATOR})
    string(STRIP "${IR_TERRAIN_EMULATOR} $<TARGET_FILE:ir_terrain_cli>" IR_TERRAIN_CLI_COMMAND)
    target_compile_definitions(ir_terrain_cli_tests PRIVATE
      IR_TERRAIN_CLI="${IR_TERRAIN_CLI_COMMAND}" IR_TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    gtest_discover_tests(ir_terrain_cli_tests DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60)
    # Another CMake project links the installed core (README's example program); a cross build
    # builds it with the same toolchain and runs it through the emulator.
    add_test(NAME Package.FindPackageFromInstallTree COMMAND ${CMAKE_COMMAND}
      -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
      -DCLI=$<TARGET_FILE:ir_terrain_cli> -DWORK=${PROJECT_BINARY_DIR}/find_package_test
      -DTOOLCHAIN_FILE=${CMAKE_TOOLCHAIN_FILE} "-DEMULATOR=${IR_TERRAIN_EMULATOR}"
      -P ${PROJECT_SOURCE_DIR}/cmake/test_find_package.cmake)
  endif()
  return()
endif()

# --- Tests ---------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)

  # The test drives and their bags, rendered at build time for the rostests; or, with
  # IR_TERRAIN_TEST_DATA_FROM, those another build rendered: the sanitizer build
  # reads the Release build's (scripts/test --sanitize), which are an input to what it tests and
  # took it 2.3 CPU-minutes to render sanitized. Its own simulator and bag editor are tested
  # sanitized on small bags (SimulateCommand, BagEdit).
  set(IR_TERRAIN_TEST_DATA_FROM "" CACHE PATH
    "A folder of test drives rendered by another build of this package (not rendered here)")
  if(IR_TERRAIN_TEST_DATA_FROM)
    set(IR_TERRAIN_TEST_DATA ${IR_TERRAIN_TEST_DATA_FROM})
  else()
    set(IR_TERRAIN_TEST_DATA ${PROJECT_BINARY_DIR}/test_data)
  endif()

  # The gtests of the core and the command line (scripts/test runs them here, in the Release and
  # the sanitizer builds; OFF leaves them to a plain CMake build).
  option(IR_TERRAIN_CORE_GTESTS "catkin: build and run the core and command-line gtests" ON)
  if(IR_TERRAIN_CORE_GTESTS)
    catkin_add_gtest(ir_terrain_core_tests test/gtest_main.cpp ${IR_TERRAIN_CORE_TEST_SOURCES})
    ir_terrain_configure_gtest(ir_terrain_core_tests)
    catkin_add_gtest(ir_terrain_offline_tests test/gtest_main.cpp ${IR_TERRAIN_OFFLINE_TEST_SOURCES})
    ir_terrain_configure_gtest(ir_terrain_offline_tests)

    # The ROS layer's conversions, without a master.
    catkin_add_gtest(ir_terrain_ros_tests test/gtest_main.cpp
      test/ros_io/test_bag_edit.cpp test/ros_io/test_bag_export.cpp
      test/ros_io/test_camera_info_conversion.cpp test/ros_io/test_image_conversion.cpp
      test/ros_io/test_parameter_agreement.cpp test/ros_io/test_terrain_messages.cpp)
    target_include_directories(ir_terrain_ros_tests SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_compile_definitions(ir_terrain_ros_tests PRIVATE
      IR_TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      IR_TERRAIN_BAG_EDIT="$<TARGET_FILE:ir_terrain_bag_edit>")
    add_dependencies(ir_terrain_ros_tests ir_terrain_bag_edit)
    target_link_libraries(ir_terrain_ros_tests ir_terrain_ros ir_terrain_bag_export
      ir_terrain_messages)
    ir_terrain_precompile_headers(ir_terrain_ros_tests <gtest/gtest.h> <ros/ros.h>)

    # Command-line checks: bad options are refused with messages naming them.
    # Here with ROS: `simulate --bag` and `export`.
    catkin_add_gtest(ir_terrain_cli_tests test/gtest_main.cpp test/tools/test_cli.cpp)
    target_compile_definitions(ir_terrain_cli_tests PRIVATE
      IR_TERRAIN_CLI="$<TARGET_FILE:ir_terrain_cli>" IR_TERRAIN_CLI_WITH_ROSBAG
      IR_TERRAIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_dependencies(ir_terrain_cli_tests ir_terrain_cli)
  endif()

  set(IR_TERRAIN_TEST_BAGS "")
  # ir_terrain_test_bag(OUTPUT COMMENT COMMAND... DEPENDS...): one bag of the test data.
  function(ir_terrain_test_bag output comment)
    set(IR_TERRAIN_TEST_BAGS ${IR_TERRAIN_TEST_BAGS} ${IR_TERRAIN_TEST_DATA}/${output} PARENT_SCOPE)
    if(NOT IR_TERRAIN_TEST_DATA_FROM)
      add_custom_command(OUTPUT ${IR_TERRAIN_TEST_DATA}/${output}
        COMMAND ${CMAKE_COMMAND} -E make_directory ${IR_TERRAIN_TEST_DATA} ${ARGN}
        COMMENT "${comment}")
    endif()
  endfunction()
  function(ir_terrain_simulated_bag output comment)
    string(REPLACE ".bag" "" drive ${output})
    ir_terrain_test_bag(${output} "${comment}"
      COMMAND $<TARGET_FILE:ir_terrain_cli> simulate ${ARGN} --out ${IR_TERRAIN_TEST_DATA}/${drive}
              --bag ${IR_TERRAIN_TEST_DATA}/${output}
      DEPENDS ir_terrain_cli)
    set(IR_TERRAIN_TEST_BAGS ${IR_TERRAIN_TEST_BAGS} PARENT_SCOPE)
  endfunction()
  # Copies with the faults of real recordings (ir_terrain_bag_edit).
  function(ir_terrain_edited_bag input output)
    ir_terrain_test_bag(${output} "Test bag ${output}"
      COMMAND $<TARGET_FILE:ir_terrain_bag_edit> --in ${IR_TERRAIN_TEST_DATA}/${input}
              --out ${IR_TERRAIN_TEST_DATA}/${output} ${ARGN}
      DEPENDS ${IR_TERRAIN_TEST_DATA}/${input} ir_terrain_bag_edit)
    set(IR_TERRAIN_TEST_BAGS ${IR_TERRAIN_TEST_BAGS} PARENT_SCOPE)
  endfunction()

  # The short drive; the same as a thermal camera gives it (mono16); through a wide lens
  # (barrel distortion, camera_info's D).
  ir_terrain_simulated_bag(short_drive.bag "Rendering the short test drive"
    --frames 60 --train 20 --test 4)
  ir_terrain_simulated_bag(short_drive16.bag "Rendering the short test drive in 16 bits"
    --frames 60 --train 20 --test 4 --bit-depth 16)
  ir_terrain_simulated_bag(short_drive_distorted.bag
    "Rendering the short test drive through a distorting lens"
    --frames 60 --train 20 --test 4 --distortion=-0.25,0.08,0.001,-0.0015)
  # Drives of cameras at other rates: a 9 Hz Lepton (4 s) and a 60 Hz Boson (2 s), and the
  # Release soak's ten-fold bag. Not for the sanitizer build, whose tests do not replay them.
  if(NOT IR_TERRAIN_SANITIZE)
    ir_terrain_simulated_bag(short_drive_9hz.bag "Rendering a short test drive at 9 Hz"
      --frames 36 --fps 9 --train 12 --test 2)
    ir_terrain_simulated_bag(short_drive_60hz.bag "Rendering a short test drive at 60 Hz"
      --frames 120 --fps 60 --train 12 --test 2)
    ir_terrain_edited_bag(short_drive.bag short_drive_x10.bag --repeat 10)
  endif()
  # A drive with ponds (water, a fourth class: classes.yaml), and a nearest-neighbour model of
  # its four classes trained on it (seconds), for the nodelet's own-classes test.
  ir_terrain_simulated_bag(water_drive.bag "Rendering a short test drive with ponds"
    --frames 60 --train 20 --test 4 --seed 2 --ponds 25)
  ir_terrain_test_bag(water_drive_nn.yml "Training a four-class model on the drive with ponds"
    COMMAND $<TARGET_FILE:ir_terrain_cli> train --dataset ${IR_TERRAIN_TEST_DATA}/water_drive
            --classifier nn --out ${IR_TERRAIN_TEST_DATA}/water_drive_nn.yml --report-split none
    DEPENDS ${IR_TERRAIN_TEST_DATA}/water_drive.bag ir_terrain_cli)
  # Compressed images, a 1 s flat-field freeze, frames lost in transport, bgr8, telemetry rows.
  ir_terrain_edited_bag(short_drive.bag short_drive_jpeg.bag --compress jpeg)
  ir_terrain_edited_bag(short_drive16.bag short_drive16_png.bag --compress png)
  ir_terrain_edited_bag(short_drive16.bag short_drive16_ffc.bag --freeze 20:30)
  ir_terrain_edited_bag(short_drive.bag short_drive_drops.bag --drop 0.2 --seed 3)
  ir_terrain_edited_bag(short_drive.bag short_drive_bgr8.bag --encoding bgr8)
  ir_terrain_edited_bag(short_drive16.bag short_drive16_telemetry.bag --telemetry-rows 2)
  if(IR_TERRAIN_TEST_DATA_FROM)
    # Checked when a test needs them (not at build time: the other build may still be running).
    string(REPLACE ";" "|" IR_TERRAIN_TEST_BAG_FILES "${IR_TERRAIN_TEST_BAGS}")
    add_custom_target(ir_terrain_test_data
      COMMAND ${CMAKE_COMMAND} "-DFILES=${IR_TERRAIN_TEST_BAG_FILES}"
              -P ${PROJECT_SOURCE_DIR}/cmake/check_test_data.cmake
      VERBATIM)
  else()
    add_custom_target(ir_terrain_test_data DEPENDS ${IR_TERRAIN_TEST_BAGS})
  endif()

  # A gtest node run by rostest with launch arguments (add_rostest_gtest takes no ARGS).
  function(ir_terrain_add_rostest_gtest target launch_file source)
    cmake_parse_arguments(RT "" "" "ARGS;DEPENDENCIES" ${ARGN})
    add_executable(${target} EXCLUDE_FROM_ALL ${source} test/ros/rostest_main.cpp)
    target_include_directories(${target} PRIVATE include ${catkin_INCLUDE_DIRS} ${GTEST_INCLUDE_DIRS})
    target_link_libraries(${target} ${GTEST_LIBRARIES} ${catkin_LIBRARIES})
    add_dependencies(tests ${target})
    add_rostest(${launch_file} ARGS ${RT_ARGS} DEPENDENCIES ${target} ${RT_DEPENDENCIES})
  endfunction()

  ir_terrain_add_rostest_gtest(ir_terrain_test_simulator_bag test/ros/simulator_bag.test
    test/ros/test_simulator_bag.cpp
    ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag
    DEPENDENCIES ir_terrain_test_data)
  ir_terrain_add_rostest_gtest(ir_terrain_test_terrain_nodelet test/ros/terrain_nodelet.test
    test/ros/test_terrain_nodelet.cpp
    ARGS variant:=raw8 bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag
         dataset:=${IR_TERRAIN_TEST_DATA}/short_drive
    DEPENDENCIES ir_terrain_test_data ir_terrain_nodelet)
  # The same test on the thermal, compressed and faulty bags (one launch file each, so that
  # the test names stay short; figures measured: README, "Tests").
  foreach(variant mono16 png16 jpeg8 ffc16 drops bgr8 telemetry16 distorted water4)
    add_rostest(test/ros/terrain_nodelet_${variant}.test ARGS data:=${IR_TERRAIN_TEST_DATA}
      DEPENDENCIES ir_terrain_test_terrain_nodelet ir_terrain_test_data ir_terrain_nodelet)
  endforeach()
  target_link_libraries(ir_terrain_test_terrain_nodelet ir_terrain_offline)
  add_dependencies(ir_terrain_test_terrain_nodelet ${PROJECT_NAME}_generate_messages_cpp)
  ir_terrain_add_rostest_gtest(ir_terrain_test_lazy_subscription test/ros/lazy_subscription.test
    test/ros/test_lazy_subscription.cpp
    DEPENDENCIES ir_terrain_nodelet)
  add_dependencies(ir_terrain_test_lazy_subscription ${PROJECT_NAME}_generate_messages_cpp)
  # The tests that expect (nearly) every frame answered in real time: the sanitizer build, many
  # times slower (doc/benchmarks.md; its nodelet keeps up with 15 Hz in terrain_nodelet.test),
  # plays their bags at a tenth of the rate (3 Hz) with the waits to match, gives the bad-input
  # corpus's frames 60 s each instead of 10, and soaks 150 frames
  # of the short drive (two jumps back) at 3 Hz without the resident-memory bound
  # (AddressSanitizer's quarantine holds freed memory; LeakSanitizer checks for leaks at exit
  # instead). The Release soak: 5,000 frames at 60 Hz (soak.test).
  if(IR_TERRAIN_SANITIZE)
    set(IR_TERRAIN_SOAK_ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag frames:=150 rate:=0.1
      max_rss_growth_mb:=0 time_limit:=300)
    set(IR_TERRAIN_SLOW_ARGS rate:=0.1 timeout_s:=200 time_limit:=260)
    set(IR_TERRAIN_RESTART_ARGS rate:=0.1 window_s:=10 time_limit:=240)
    set(IR_TERRAIN_BAD_INPUT_ARGS answer_timeout:=60)
  else()
    set(IR_TERRAIN_SOAK_ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive_x10.bag)
  endif()
  # The replay test checks the nodelet keeps up with a 30 Hz bag; the sanitizer build cannot, so
  # it replays the bag slower with a budget to match (see the .test file).
  if(IR_TERRAIN_SANITIZE)
    set(IR_TERRAIN_REPLAY_TEST test/sanitize/replay_launch_slow.test)
  else()
    set(IR_TERRAIN_REPLAY_TEST test/ros/replay_launch.test)
  endif()
  ir_terrain_add_rostest_gtest(ir_terrain_test_replay_launch ${IR_TERRAIN_REPLAY_TEST}
    test/ros/test_replay_launch.cpp
    ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag
    DEPENDENCIES ir_terrain_test_data ir_terrain_nodelet)
  add_dependencies(ir_terrain_test_replay_launch ${PROJECT_NAME}_generate_messages_cpp)
  # Cameras at 9 and 60 Hz, no ~expected_rate: the rate measured, no rate error. Rates are what
  # they test, so not in the sanitizer build, which cannot keep up with them.
  if(NOT IR_TERRAIN_SANITIZE)
    foreach(rate 9hz 60hz)
      add_rostest(test/ros/replay_launch_${rate}.test ARGS data:=${IR_TERRAIN_TEST_DATA}
        DEPENDENCIES ir_terrain_test_replay_launch ir_terrain_test_data ir_terrain_nodelet)
    endforeach()
  endif()
  ir_terrain_add_rostest_gtest(ir_terrain_test_bad_input test/ros/bad_input.test
    test/ros/test_bad_input.cpp
    ARGS good_image:=${IR_TERRAIN_TEST_DATA}/short_drive/images/000000.png
         ${IR_TERRAIN_BAD_INPUT_ARGS}
    DEPENDENCIES ir_terrain_test_data ir_terrain_nodelet)
  target_link_libraries(ir_terrain_test_bad_input ir_terrain_ros)
  # The same test program on a nodelet started with a model file that cannot be loaded.
  add_rostest(test/ros/model_recovery.test
    ARGS good_image:=${IR_TERRAIN_TEST_DATA}/short_drive/images/000000.png
         ${IR_TERRAIN_BAD_INPUT_ARGS}
    DEPENDENCIES ir_terrain_test_bad_input ir_terrain_test_data ir_terrain_nodelet)
  ir_terrain_add_rostest_gtest(ir_terrain_test_soak test/ros/soak.test test/ros/test_soak.cpp
    ARGS ${IR_TERRAIN_SOAK_ARGS}
    DEPENDENCIES ir_terrain_test_data ir_terrain_nodelet)
  add_dependencies(ir_terrain_test_soak ${PROJECT_NAME}_generate_messages_cpp)
  ir_terrain_add_rostest_gtest(ir_terrain_test_manager_restart test/ros/manager_restart.test
    test/ros/test_manager_restart.cpp
    ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag ${IR_TERRAIN_RESTART_ARGS}
    DEPENDENCIES ir_terrain_test_data ir_terrain_nodelet)
  # The camera mounted by a URDF (robot_state_publisher): the nodelet's odom -> base_link.
  ir_terrain_add_rostest_gtest(ir_terrain_test_rover_frames test/ros/rover_frames.test
    test/ros/test_rover_frames.cpp
    ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag
    DEPENDENCIES ir_terrain_test_data ir_terrain_nodelet)
  ir_terrain_add_rostest_gtest(ir_terrain_test_replay_loop test/ros/replay_loop.test
    test/ros/test_replay_loop.cpp
    ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag ${IR_TERRAIN_SLOW_ARGS}
    DEPENDENCIES ir_terrain_test_data ir_terrain_nodelet)
  add_dependencies(ir_terrain_test_replay_loop ${PROJECT_NAME}_generate_messages_cpp)
  if(NOT IR_TERRAIN_TEST_DATA_FROM)
    add_dependencies(tests ir_terrain_test_data)
  endif()
endif()
