cmake_minimum_required(VERSION 3.16)
project(ir_terrain CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS
  roscpp rosbag cv_bridge sensor_msgs std_msgs geometry_msgs tf2_msgs)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d flann)
find_package(Eigen3 REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ir_terrain_core ir_terrain_ros
  CATKIN_DEPENDS roscpp rosbag cv_bridge sensor_msgs std_msgs geometry_msgs tf2_msgs
  DEPENDS OpenCV)

# --- Core library: OpenCV and Eigen only, no ROS ------------------------------------------
add_library(ir_terrain_core
  src/core/common/camera_intrinsics.cpp
  src/core/common/terrain_class.cpp
  src/core/dataset/dataset.cpp
  src/core/simulation/procedural_noise.cpp
  src/core/simulation/terrain_world.cpp
  src/core/simulation/drive_trajectory.cpp
  src/core/simulation/image_texture.cpp
  src/core/simulation/ir_appearance.cpp
  src/core/simulation/sensor_model.cpp
  src/core/simulation/ir_renderer.cpp
  src/core/simulation/drive_simulation.cpp
  src/core/visualization/contact_sheet.cpp
)
target_include_directories(ir_terrain_core PUBLIC include ${OpenCV_INCLUDE_DIRS})
target_link_libraries(ir_terrain_core PUBLIC ${OpenCV_LIBS} Eigen3::Eigen)

# --- ROS layer: message conversion, bag I/O -----------------------------------------------
add_library(ir_terrain_ros
  src/ros/drive_bag_writer.cpp
)
target_include_directories(ir_terrain_ros PUBLIC include ${catkin_INCLUDE_DIRS})
target_link_libraries(ir_terrain_ros PUBLIC ir_terrain_core ${catkin_LIBRARIES})

# --- Command-line tools on the core --------------------------------------------------------
add_executable(ir_terrain_cli
  src/tools/ir_terrain_main.cpp
  src/tools/argument_parser.cpp
  src/tools/progress_bar.cpp
  src/tools/simulate_command.cpp
)
set_target_properties(ir_terrain_cli PROPERTIES OUTPUT_NAME ir_terrain)
target_link_libraries(ir_terrain_cli PRIVATE ir_terrain_core ir_terrain_ros)

# --- Tests ---------------------------------------------------------------------------------
if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)

  catkin_add_gtest(ir_terrain_core_tests
    test/core/main.cpp
    test/core/simulation/test_simulation.cpp
    test/core/dataset/test_dataset.cpp
  )
  target_link_libraries(ir_terrain_core_tests ir_terrain_core)

  # Command-line checks: bad options are refused with messages naming them.
  catkin_add_gtest(ir_terrain_cli_tests test/core/main.cpp test/tools/test_cli.cpp)
  target_compile_definitions(ir_terrain_cli_tests PRIVATE
    IR_TERRAIN_CLI="$<TARGET_FILE:ir_terrain_cli>")
  add_dependencies(ir_terrain_cli_tests ir_terrain_cli)

  # A short simulated drive with its bag, rendered at build time for the rostests.
  set(IR_TERRAIN_TEST_DATA ${PROJECT_BINARY_DIR}/test_data)
  add_custom_command(
    OUTPUT ${IR_TERRAIN_TEST_DATA}/short_drive.bag
    COMMAND ${CMAKE_COMMAND} -E make_directory ${IR_TERRAIN_TEST_DATA}
    COMMAND $<TARGET_FILE:ir_terrain_cli> simulate --frames 60 --train 20 --test 4
            --out ${IR_TERRAIN_TEST_DATA}/short_drive --bag ${IR_TERRAIN_TEST_DATA}/short_drive.bag
    DEPENDS ir_terrain_cli
    COMMENT "Rendering the short test drive")
  add_custom_target(ir_terrain_test_data DEPENDS ${IR_TERRAIN_TEST_DATA}/short_drive.bag)

  # A gtest node run by rostest with launch arguments (add_rostest_gtest takes no ARGS).
  function(ir_terrain_add_rostest_gtest target launch_file source)
    cmake_parse_arguments(RT "" "" "ARGS;DEPENDENCIES" ${ARGN})
    add_executable(${target} EXCLUDE_FROM_ALL ${source})
    target_include_directories(${target} PRIVATE include ${catkin_INCLUDE_DIRS} ${GTEST_INCLUDE_DIRS})
    target_link_libraries(${target} ${GTEST_LIBRARIES} ${catkin_LIBRARIES})
    add_dependencies(tests ${target})
    add_rostest(${launch_file} ARGS ${RT_ARGS} DEPENDENCIES ${target} ${RT_DEPENDENCIES})
  endfunction()

  ir_terrain_add_rostest_gtest(ir_terrain_test_simulator_bag test/ros/simulator_bag.test
    test/ros/test_simulator_bag.cpp
    ARGS bag:=${IR_TERRAIN_TEST_DATA}/short_drive.bag
    DEPENDENCIES ir_terrain_test_data)
  add_dependencies(tests ir_terrain_test_data)
endif()
