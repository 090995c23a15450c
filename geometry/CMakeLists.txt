coseek_add_module(geometry
  PUBLIC_DEPS Eigen3::Eigen
  PRIVATE_DEPS CGAL::CGAL fcl)
