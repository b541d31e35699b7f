exc_add_test(exc_planning_test SOURCES planner_test.cpp plan_worker_test.cpp LIBS exc_planning LABELS planning)
