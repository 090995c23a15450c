coseek_add_module(geometry
  PUBLIC_DEPS coseek::core Eigen3::Eigen
  PRIVATE_DEPS CGAL::CGAL fcl)
