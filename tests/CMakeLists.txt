find_package(GTest REQUIRED)
# Test-only independent physics reference (libmujoco-dev). Debian's mujoco CMake package names include
# folders of optional dependencies that need not be installed, so the library is found directly.
find_library(MUJOCO_LIBRARY mujoco)
find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h)
include(GoogleTest)

# Every test carries one label, its cost tier (scripts/test runs them tier by tier):
#   unit         milliseconds to a second each: the maths, the parsers, the solvers on one problem
#   integration  closed loops: seconds each
#   campaign     identification campaigns and long closed loops, whose cost is simulated time: tens of seconds
#                under the sanitizers, so release build only (their code runs under the sanitizers in the cli
#                tier's `identify friction` and in the integration tier's shorter loops)
#   realtime     on the wall clock (paced loops, solver threads): run alone, never under the sanitizers
#   cli          the command line end to end
#   install      the installed package used by a separate project
# scara_test(name tier [ONE_PROCESS] [COST seconds] [LIBRARIES lib...]) builds name.cc into name and adds
# its tests to ctest, as in Ceres: each test its own ctest test, or with ONE_PROCESS the whole executable as
# one (its tests share what they compute once, e.g. a measurement campaign). COST, about the test's seconds
# under the sanitizers, lets ctest start the longest tests first.
function(scara_test name tier)
  cmake_parse_arguments(arg "ONE_PROCESS" "COST" "LIBRARIES" ${ARGN})
  add_executable(${name} ${name}.cc)
  set_target_properties(${name} PROPERTIES SCARA_TEST_CODE ON)  # ASan without UBSan (CMakeLists.txt)
  target_link_libraries(${name} PRIVATE scara scara_ipopt_timers GTest::gtest GTest::gtest_main ${arg_LIBRARIES}
                                        ${SCARA_ALLOCATOR_LIBRARIES})
  target_compile_definitions(${name} PRIVATE SCARA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             SCARA_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(properties LABELS ${tier})
  if(tier STREQUAL "realtime")
    # One at a time, even when ctest runs others in parallel. (Each test's own deadlines end it in seconds;
    # scripts/test gives the tier a timeout per test for a hang on the wall clock.)
    list(APPEND properties RUN_SERIAL TRUE)
  endif()
  if(arg_COST)
    list(APPEND properties COST ${arg_COST})
  endif()
  if(arg_ONE_PROCESS)
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES ${properties})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${properties})
  endif()
endfunction()

scara_test(params_test unit)
scara_test(arm_kinematics_test unit)
scara_test(arm_dynamics_test unit)
scara_test(pendulum_test unit)
scara_test(coupled_model_test unit)
scara_test(second_order_jet_test unit)
scara_test(friction_model_test unit)
scara_test(plant_test unit)
scara_test(csv_test unit)
scara_test(kkt_ldlt_test unit)
scara_test(iteration_times_test unit)
scara_test(ring_window_test unit)
if(MUJOCO_LIBRARY AND MUJOCO_INCLUDE_DIR)
  scara_test(mujoco_crosscheck_test unit LIBRARIES ${MUJOCO_LIBRARY})
  target_include_directories(mujoco_crosscheck_test PRIVATE ${MUJOCO_INCLUDE_DIR})
else()
  message(WARNING "MuJoCo (libmujoco-dev) not found: the independent physics cross-check is not built")
endif()
scara_test(riccati_test unit)
scara_test(estimator_test unit)
scara_test(savitzky_golay_test unit)
scara_test(dynamic_compensation_test unit)
scara_test(polygon_fit_test unit)
scara_test(optimal_control_problem_test unit)
scara_test(nmpc_solver_test unit)
scara_test(ipopt_timers_test unit LIBRARIES ${IPOPT_LIBRARY})
target_include_directories(ipopt_timers_test PRIVATE ${IPOPT_INCLUDE_DIR}/coin)
target_compile_definitions(ipopt_timers_test PRIVATE HAVE_CSTDDEF)
scara_test(ipopt_adapter_test unit LIBRARIES ${IPOPT_LIBRARY})  # includes the private TNLP's header
target_include_directories(ipopt_adapter_test PRIVATE ${IPOPT_INCLUDE_DIR}/coin)
target_compile_definitions(ipopt_adapter_test PRIVATE HAVE_CSTDDEF)
scara_test(plan_feedback_test unit)
scara_test(plan_follower_test unit)
scara_test(report_test unit)
scara_test(robot_link_test unit)
scara_test(robot_side_test unit)
scara_test(udp_socket_test unit)
scara_test(link_faults_test unit)
scara_test(udp_robot_test unit)
scara_test(safe_stop_test unit)
scara_test(experiment_file_test unit)

scara_test(closed_loop_test integration COST 5)
scara_test(inertia_identification_test integration COST 8)
scara_test(mpc_controller_test integration COST 50)

if(NOT SCARA_SANITIZE)
  if(SCARA_ALLOCATOR_LIBRARIES)
    scara_test(allocator_test unit LIBRARIES ${CMAKE_DL_LIBS})
  endif()
  scara_test(friction_identification_test campaign ONE_PROCESS COST 20)
  scara_test(mpc_workspace_edge_test campaign COST 15)
  scara_test(shipped_experiments_test campaign)
  scara_test(mpc_threaded_test realtime)
  scara_test(robot_loopback_test realtime)
endif()

# The command line, end to end.
scara_test(campaign_test cli)  # experiment campaigns: the cases run as scara-balance processes
target_compile_definitions(campaign_test PRIVATE SCARA_CLI="$<TARGET_FILE:scara-balance>")
add_dependencies(campaign_test scara-balance)
add_test(NAME cli_test COMMAND ${CMAKE_COMMAND} -E env SCARA_BIN=$<TARGET_FILE:scara-balance>
         bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_test PROPERTIES LABELS cli)
if(NOT SCARA_SANITIZE)
  add_test(NAME cli_realtime_test COMMAND ${CMAKE_COMMAND} -E env SCARA_BIN=$<TARGET_FILE:scara-balance>
           bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh ${PROJECT_SOURCE_DIR} realtime)
  set_tests_properties(cli_realtime_test PROPERTIES LABELS realtime RUN_SERIAL TRUE TIMEOUT 180)
endif()

# The installed CMake package, used by a separate project (not under the sanitizers: the consumer is an
# ordinary build and cannot link an instrumented library).
if(NOT SCARA_SANITIZE)
  add_test(NAME install_consumer_test
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(install_consumer_test PROPERTIES LABELS install)
endif()
