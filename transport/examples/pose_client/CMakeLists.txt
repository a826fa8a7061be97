# A client of the installed mvpd package: prints each pose frame's persons.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/usr/local && cmake --build build
cmake_minimum_required(VERSION 3.22)
project(pose_client LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(mvpd 0.1 REQUIRED)
add_executable(pose_client main.cpp)
target_link_libraries(pose_client PRIVATE mvpd::client)
