# The ros2_control-shaped example, linked with the README's snippet.
#   cargo build -p usde-ffi --release
#   cmake -S examples/cpp -B target/examples-cpp -DUSDE_DIR=$PWD && cmake --build target/examples-cpp
cmake_minimum_required(VERSION 3.16)
project(usde_ros2_like CXX)
set(CMAKE_CXX_STANDARD 17)

# --- the README's snippet ---
set(USDE_DIR "" CACHE PATH "the usde repository (after cargo build -p usde-ffi --release)")
add_library(usde SHARED IMPORTED)
set_target_properties(usde PROPERTIES
  IMPORTED_LOCATION "${USDE_DIR}/target/release/libusde_ffi.so"
  INTERFACE_INCLUDE_DIRECTORIES "${USDE_DIR}/crates/ffi/include")
# --- end of the snippet ---

add_executable(ros2_like_controller ros2_like_controller.cpp)
target_compile_options(ros2_like_controller PRIVATE -ffp-contract=off)
target_link_libraries(ros2_like_controller PRIVATE usde)
