# The robot's autonomy: everything between its sensors (RobotSensors) and its commands. It never
# sees the simulator (docs/architecture.md).
coseek_add_module(robot
  PUBLIC_DEPS coseek::core coseek::geometry coseek::mapping coseek::perception coseek::reasoning
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
