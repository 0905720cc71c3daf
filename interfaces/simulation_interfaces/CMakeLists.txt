cmake_minimum_required(VERSION 3.8)
project(simulation_interfaces)

# The simulation_interfaces 1.6.1 layout (ROS 2 Kilted; Jazzy ships 1.5.1), which
# fluidrig serves. Build it in a ROS 2 workspace with
# `colcon build --packages-select simulation_interfaces`.
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Bounds.msg"
  "msg/EntityCategory.msg"
  "msg/EntityFilters.msg"
  "msg/EntityInfo.msg"
  "msg/EntityState.msg"
  "msg/NamedPose.msg"
  "msg/Resource.msg"
  "msg/Result.msg"
  "msg/SimulationState.msg"
  "msg/SimulatorFeatures.msg"
  "msg/SpawnEntity.msg"
  "msg/SpawnResult.msg"
  "msg/Spawnable.msg"
  "msg/TagsFilter.msg"
  "msg/WorldResource.msg"
  "srv/DeleteEntity.srv"
  "srv/GetAvailableWorlds.srv"
  "srv/GetCurrentWorld.srv"
  "srv/GetEntities.srv"
  "srv/GetEntitiesStates.srv"
  "srv/GetEntityBounds.srv"
  "srv/GetEntityInfo.srv"
  "srv/GetEntityState.srv"
  "srv/GetNamedPoseBounds.srv"
  "srv/GetNamedPoses.srv"
  "srv/GetSimulationState.srv"
  "srv/GetSimulatorFeatures.srv"
  "srv/GetSpawnables.srv"
  "srv/LoadWorld.srv"
  "srv/ResetSimulation.srv"
  "srv/SetEntityInfo.srv"
  "srv/SetEntityState.srv"
  "srv/SetSimulationState.srv"
  "srv/SpawnEntities.srv"
  "srv/SpawnEntity.srv"
  "srv/StepSimulation.srv"
  "srv/UnloadWorld.srv"
  "action/SimulateSteps.action"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
