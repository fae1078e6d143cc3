cmake_minimum_required(VERSION 3.25)
project(loupe VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

include(GNUInstallDirs)

option(LOUPE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LOUPE_BUILD_BENCH "Build the Google Benchmark programs" ON)
# scripts/fuzz.sh: clang, every target instrumented for libFuzzer with ASan + UBSan, the fuzz
# programs instead of the replay (fuzz/CMakeLists.txt).
option(LOUPE_FUZZ "Build the libFuzzer programs (clang)" OFF)
if(LOUPE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "LOUPE_FUZZ needs clang (scripts/fuzz.sh sets it)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# scripts/test.sh --sanitize: every target under AddressSanitizer and UndefinedBehaviorSanitizer
# (any compiler), undefined behaviour fatal so that a test meeting it fails.
option(LOUPE_SANITIZE "Build with ASan + UBSan" OFF)
if(LOUPE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings are set per target (no global flags): see loupe_warnings().
function(loupe_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
endfunction()

# One library per module from the *.cc files of its folder, linked PUBLIC to the modules below it.
function(loupe_add_module target)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  add_library(${target} ${sources})
  target_link_libraries(${target} PUBLIC ${ARGN})
  loupe_warnings(${target})
endfunction()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio aruco ximgproc)
find_package(nlohmann_json REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 REQUIRED)
find_package(assimp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(embree 3 REQUIRED)

add_subdirectory(src/core)
add_subdirectory(src/render)
add_subdirectory(src/hw)
add_subdirectory(src/calib)
add_subdirectory(src/tracking)
add_subdirectory(src/assembly)
add_subdirectory(src/ui)
add_subdirectory(tools/make_models)
add_subdirectory(src/app)
include(cmake/packaging.cmake)

if(LOUPE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
add_subdirectory(fuzz)
if(LOUPE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
