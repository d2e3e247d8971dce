# Link only the PCL libraries we need, directly, instead of find_package(PCL): the full
# package drags in ~35 VTK targets and Qt include paths that symscan does not use.
find_path(PCL_INCLUDE_DIR pcl/point_types.h PATH_SUFFIXES pcl-1.13 REQUIRED)
set(SYMSCAN_PCL_LIBS)
foreach(comp common kdtree search features keypoints filters)
  find_library(PCL_${comp}_LIB pcl_${comp} REQUIRED)
  list(APPEND SYMSCAN_PCL_LIBS ${PCL_${comp}_LIB})
endforeach()
find_package(Boost REQUIRED)
add_library(symscan_pcl INTERFACE)
target_include_directories(symscan_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIR})
find_path(FLANN_INCLUDE_DIR flann/flann.hpp)
target_link_libraries(symscan_pcl INTERFACE ${SYMSCAN_PCL_LIBS} Eigen3::Eigen Boost::boost OpenMP::OpenMP_CXX)
