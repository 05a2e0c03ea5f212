# scara::ocp — the NMPC's optimal control problem and its solver (README.md in this folder).
# Beneath it only scara::base (common, params, model); Ipopt and SuiteSparse stay private: their headers
# are included only under ocp/src/.
add_library(scara_ocp
  src/optimal_control_problem.cc
  src/ipopt_adapter.cc
  src/kkt_ldlt.cc
  src/nmpc_solver.cc
  src/plan_feedback.cc
)
add_library(scara::ocp ALIAS scara_ocp)
set_target_properties(scara_ocp PROPERTIES EXPORT_NAME ocp)
target_include_directories(scara_ocp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(scara_ocp PUBLIC scara::base PRIVATE ${IPOPT_LIBRARY} ${LDL_LIBRARY}
  ${SUITESPARSECONFIG_LIBRARY})
# HAVE_CSTDDEF is what Ipopt's pkg-config file asks for.
target_include_directories(scara_ocp PRIVATE ${IPOPT_INCLUDE_DIR}/coin)
target_compile_definitions(scara_ocp PRIVATE HAVE_CSTDDEF)

# Ipopt 3.11's timing statistics switched off (src/ipopt_timers.h): linked into the project's executables
# (the command line, the tests, the benchmarks), not part of scara::ocp or the installed package.
add_library(scara_ipopt_timers OBJECT src/ipopt_timers.cc)
target_include_directories(scara_ipopt_timers PRIVATE ${IPOPT_INCLUDE_DIR}/coin)
target_compile_definitions(scara_ipopt_timers PRIVATE HAVE_CSTDDEF)
