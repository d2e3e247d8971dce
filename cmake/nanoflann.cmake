# Debian's nanoflann 1.4.3 reports itself as 1.4.2 and uses the pre-1.5 API, so no version is
# requested and the code is written against that API.
find_path(NANOFLANN_INCLUDE_DIR nanoflann.hpp REQUIRED)
add_library(symscan_nanoflann INTERFACE)
target_include_directories(symscan_nanoflann SYSTEM INTERFACE ${NANOFLANN_INCLUDE_DIR})
