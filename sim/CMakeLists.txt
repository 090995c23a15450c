coseek_add_module(sim
  PUBLIC_DEPS coseek::core coseek::geometry coseek::mapping coseek::perception coseek::datasets
              coseek::reasoning coseek::robot
  PRIVATE_DEPS embree yaml-cpp nlohmann_json::nlohmann_json opencv_core opencv_imgproc
               opencv_imgcodecs TBB::tbb Boost::headers
  # scenes_dir(): the source tree's scenes, else the installed ones.
  DEFINITIONS COSEEK_SOURCE_SCENES_DIR="${PROJECT_SOURCE_DIR}/datasets/scenes"
              COSEEK_INSTALL_SCENES_DIR="${CMAKE_INSTALL_PREFIX}/share/coseek/scenes"
  # plot_script_path(): scripts/plot_experiment.py of the source tree, else the installed one.
              COSEEK_SOURCE_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts"
              COSEEK_INSTALL_SCRIPTS_DIR="${CMAKE_INSTALL_PREFIX}/share/coseek/scripts")
