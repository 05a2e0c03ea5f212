find_package(GTest REQUIRED)
# Test-only independent physics reference (libmujoco-dev). Debian's mujoco CMake package names include
# folders of optional dependencies that need not be installed, so the library is found directly.
find_library(MUJOCO_LIBRARY mujoco)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
include(GoogleTest)

# One helper registers each test, as in Ceres: scara_test(name) builds name.cc into name and adds it to ctest.
function(scara_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE scara GTest::gtest GTest::gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE SCARA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SCARA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

scara_test(params_test)
scara_test(arm_kinematics_test)
scara_test(arm_dynamics_test)
scara_test(pendulum_test)
scara_test(coupled_model_test)
scara_test(second_order_jet_test)
scara_test(friction_model_test)
scara_test(plant_test)
scara_test(csv_test)
scara_test(kkt_ldlt_test)
if(MUJOCO_LIBRARY AND MUJOCO_INCLUDE_DIR)
  scara_test(mujoco_crosscheck_test ${MUJOCO_LIBRARY})
  target_include_directories(mujoco_crosscheck_test PRIVATE ${MUJOCO_INCLUDE_DIR})
else()
  message(WARNING "MuJoCo (libmujoco-dev) not found: the independent physics cross-check is not built")
endif()

# The command line, end to end.
add_test(NAME cli_test COMMAND ${CMAKE_COMMAND} -E env SCARA_BIN=$<TARGET_FILE:scara-balance>
         bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_test PROPERTIES LABELS cli)

# The installed CMake package, used by a separate project (not under the sanitizers: the consumer is an
# ordinary build and cannot link an instrumented library).
if(NOT SCARA_SANITIZE)
  add_test(NAME install_consumer_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(install_consumer_test PROPERTIES LABELS install)
endif()

scara_test(riccati_test)
scara_test(estimator_test)
scara_test(dynamic_compensation_test)
scara_test(closed_loop_test)
scara_test(polygon_fit_test)
scara_test(friction_identification_test)
scara_test(inertia_identification_test)
scara_test(optimal_control_problem_test)
scara_test(nmpc_solver_test)
scara_test(plan_feedback_test)
scara_test(mpc_controller_test)
