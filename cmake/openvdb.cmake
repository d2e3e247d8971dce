# OpenVDB has no CMake config package on Debian, so its Find module (shipped with the -dev
# package) is used. The module needs Boost iostreams (libboost-iostreams-dev).
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED)
