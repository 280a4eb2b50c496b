# Parameterisations of a stone, correspondence, the Ceres fit, covariance and reports.
# dlib is used header-only (its Hungarian solver), so it needs no link.
find_package(Ceres REQUIRED)
file(GLOB facetlab_inverse_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(facetlab_inverse_sources)
  add_library(facetlab_inverse STATIC ${facetlab_inverse_sources})
  target_include_directories(facetlab_inverse PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(facetlab_inverse PUBLIC facetlab_forward facetlab_calib Ceres::ceres)
  facetlab_project_target(facetlab_inverse)
else()
  add_library(facetlab_inverse INTERFACE)
  target_link_libraries(facetlab_inverse INTERFACE facetlab_forward facetlab_calib)
endif()
