# CMake toolchain file: cross-build for Debian 12 arm64 (aarch64-linux-gnu) on an amd64 host.
#
# Needs on the host:  g++-aarch64-linux-gnu  qemu-user   (Debian packages)
# and an arm64 sysroot made of extracted Debian arm64 .debs (scripts/setup_arm64),
# default /opt/ir_terrain-arm64-sysroot, override with -DIR_TERRAIN_ARM64_SYSROOT=...
# or the environment variable IR_TERRAIN_ARM64_SYSROOT.
#
# Usage:
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=cmake/toolchains/aarch64-linux-gnu.cmake
#   cmake --build build-arm64 -j2 && (cd build-arm64 && ctest --output-on-failure)
# ctest (and gtest_discover_tests) run the aarch64 test binaries through qemu-aarch64.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

if(NOT IR_TERRAIN_ARM64_SYSROOT)
  if(DEFINED ENV{IR_TERRAIN_ARM64_SYSROOT})
    set(IR_TERRAIN_ARM64_SYSROOT "$ENV{IR_TERRAIN_ARM64_SYSROOT}")
  else()
    set(IR_TERRAIN_ARM64_SYSROOT /opt/ir_terrain-arm64-sysroot)
  endif()
endif()
# try_compile() projects re-read this file: forward the variable to them.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES IR_TERRAIN_ARM64_SYSROOT)

if(NOT EXISTS "${IR_TERRAIN_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu/cmake/opencv4/OpenCVConfig.cmake")
  message(FATAL_ERROR "arm64 sysroot not found at ${IR_TERRAIN_ARM64_SYSROOT} (run scripts/setup_arm64)")
endif()

set(CMAKE_C_COMPILER   aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# --sysroot for compile and link. The Debian cross gcc still searches its own
# /usr/aarch64-linux-gnu (libc/libstdc++ of the *-arm64-cross packages) first; the
# sysroot supplies everything else (OpenCV, gtest, zlib, ...).
set(CMAKE_SYSROOT "${IR_TERRAIN_ARM64_SYSROOT}")

# Search headers/libs/CMake packages ONLY in the sysroot (never the amd64 ones in
# /usr/lib/x86_64-linux-gnu), but programs (protoc, python, ...) on the host.
set(CMAKE_FIND_ROOT_PATH "${IR_TERRAIN_ARM64_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# pkg-config (if used) must also look in the sysroot only.
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${IR_TERRAIN_ARM64_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR} "${IR_TERRAIN_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${IR_TERRAIN_ARM64_SYSROOT}/usr/share/pkgconfig")

# The linker must find the indirect dependencies of libopencv_*.so (gdal, tbb, blas...),
# which live in the non-merged-/usr sysroot in both lib/ and usr/lib/.
set(_arm64_rpath_link
  "-Wl,-rpath-link,${IR_TERRAIN_ARM64_SYSROOT}/lib/aarch64-linux-gnu"
  "-Wl,-rpath-link,${IR_TERRAIN_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu")
string(JOIN " " _arm64_rpath_link ${_arm64_rpath_link})
set(CMAKE_EXE_LINKER_FLAGS_INIT    "${_arm64_rpath_link}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_arm64_rpath_link}")
set(CMAKE_MODULE_LINKER_FLAGS_INIT "${_arm64_rpath_link}")

# Run target binaries (ctest, gtest_discover_tests, add_custom_command using the
# target) under qemu-user with the sysroot as ELF interpreter prefix.
find_program(IR_TERRAIN_QEMU_AARCH64 NAMES qemu-aarch64 qemu-aarch64-static REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR "${IR_TERRAIN_QEMU_AARCH64};-L;${IR_TERRAIN_ARM64_SYSROOT}")
