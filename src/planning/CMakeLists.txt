# exc_planning: Cartesian paths, inverse kinematics along them, time scaling, the dig and grade
# planners. Outputs control::JointTrajectory / control::TaskPlan (the controllers' value types).
add_library(exc_planning STATIC
  path.cpp
  planner.cpp
  tasks.cpp
  plan_worker.cpp
)
target_link_libraries(exc_planning PUBLIC exc_core exc_control Threads::Threads PRIVATE exc_options)
