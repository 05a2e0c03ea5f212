cmake_minimum_required(VERSION 3.25)
project(scara_balance VERSION 0.1.0 LANGUAGES CXX)

# --- build settings ----------------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# The static libraries' objects compile without waiting for the libraries they link (only links wait).
set(CMAKE_OPTIMIZE_DEPENDENCIES ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SCARA_BUILD_TESTS "Build the unit and integration tests" ON)
option(SCARA_BUILD_BENCHMARKS "Build the Google Benchmark binaries" ON)
option(SCARA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SCARA_TCMALLOC "Link the executables with gperftools' tcmalloc (not under the sanitizers)" ON)
option(SCARA_WERROR "Treat warnings as errors" OFF)
option(SCARA_CCACHE "Compile through ccache when it is installed (scripts/build shares its cache across clones)" ON)
if(SCARA_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(CCACHE_PROGRAM ccache)
  if(CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  endif()
endif()

add_compile_options(-Wall -Wextra)
# LLVM's linker when installed (scripts/setup installs lld): it links a test in 0.8 s where ld.bfd takes 1.8.
find_program(SCARA_LLD ld.lld)
if(SCARA_LLD)
  add_link_options(-fuse-ld=lld)
endif()
# libm functions without errno side effects can be merged and fused (sin + cos -> sincos); nothing here
# reads errno.
add_compile_options(-fno-math-errno)
if(SCARA_WERROR)
  add_compile_options(-Werror)
endif()
if(SCARA_SANITIZE)
  # AddressSanitizer everywhere; UBSan on the library and the command line, not on the tests' own code
  # (targets with SCARA_TEST_CODE set: Eigen expressions and GoogleTest macros, whose compile time UBSan
  # raises by half again, docs/performance.md "Tests and CI"). GCC 12 reports false -Wmaybe-uninitialized
  # inside libstdc++'s <regex> when sanitizing.
  add_compile_options(-fsanitize=address -fno-omit-frame-pointer -Wno-maybe-uninitialized
                      "$<$<NOT:$<BOOL:$<TARGET_PROPERTY:SCARA_TEST_CODE>>>:-fsanitize=undefined;-fno-sanitize-recover=undefined>")
  # Under ASan Eigen switches to its own aligned malloc (it cannot trust the interceptor), while Ceres'
  # prebuilt library frees with plain free(): Eigen's inline allocation code, merged across the two, then
  # trips a "bad-free" (seen in Ceres' covariance with a manifold). glibc's and ASan's malloc are 16-byte
  # aligned on x86-64, which is all Eigen needs without AVX.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- dependencies (Debian packages only) -------------------------------------------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 of the robot link's packets
# Ipopt 3.11 (coinor-libipopt-dev, MUMPS inside) ships no CMake package: its header folder and library.
find_path(IPOPT_INCLUDE_DIR coin/IpIpoptApplication.hpp REQUIRED)
find_library(IPOPT_LIBRARY ipopt REQUIRED)
# SuiteSparse (libsuitesparse-dev): LDL behind the NMPC's KKT factorisation (ocp/src/kkt_ldlt.h).
find_path(SUITESPARSE_INCLUDE_DIR suitesparse/ldl.h REQUIRED)
find_library(LDL_LIBRARY ldl REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
# The executables' allocator (the command line, the tests, the benchmarks; not the installed libraries, where
# it would change a user's program): gperftools' tcmalloc (libgoogle-perftools-dev) in place of glibc's
# malloc. Ipopt allocates and frees its vectors in every iteration, and with tcmalloc's thread caches a warm
# solve is about 1.1x faster (docs/performance.md "The real-time levers"; allocator_test checks that it is
# the one in use). The sanitizers bring their own allocator. The executables name none of its symbols, so
# the link keeps it explicitly (--no-as-needed). -DSCARA_TCMALLOC=OFF: glibc's malloc.
set(SCARA_ALLOCATOR_LIBRARIES "")
if(SCARA_TCMALLOC AND NOT SCARA_SANITIZE)
  find_library(TCMALLOC_MINIMAL_LIBRARY tcmalloc_minimal REQUIRED)
  set(SCARA_ALLOCATOR_LIBRARIES "-Wl,--push-state,--no-as-needed" ${TCMALLOC_MINIMAL_LIBRARY} "-Wl,--pop-state")
endif()

include(GNUInstallDirs)

# --- the libraries -----------------------------------------------------------------------------------
# Three targets, each depending only on those above it (docs/architecture.md "Targets"):
#   scara::base  common (errors, parsing, statistics, the Riccati solver), params, model
#   scara::ocp   the optimal control problem and its Ipopt solver (ocp/CMakeLists.txt)
#   scara::scara plant, hw, estimation, control, ident, runtime, io, report
add_library(scara_base
  src/common/error.cc
  src/common/parse.cc
  src/common/riccati.cc
  src/common/statistics.cc
  src/params/yaml_reader.cc
  src/params/params.cc
  src/params/scenario.cc
  src/params/faults.cc
  src/params/experiment_file.cc
  src/model/arm_kinematics.cc
  src/model/pendulum.cc
  src/model/coupled_model.cc
  src/model/second_order_instantiations.cc
  src/model/friction_model.cc
)
add_library(scara::base ALIAS scara_base)
set_target_properties(scara_base PROPERTIES EXPORT_NAME base)
target_include_directories(scara_base PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# ceres::Jet (header-only) appears in the public model headers as an explicitly instantiated scalar.
target_link_libraries(scara_base PUBLIC Eigen3::Eigen Ceres::ceres PRIVATE yaml-cpp)
# The model's Jet instantiations: every Jet operation is a small Eigen expression on its derivative vector,
# and with GCC's default growth limits for a unit and a function most of them stay out-of-line calls. With
# these limits they are inlined and the NMPC's interval Jacobian (BM_StepWithJacobian) takes 3.0 instead of
# 5.6 us (docs/performance.md); the double code is unchanged.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND NOT SCARA_SANITIZE)
  set_source_files_properties(src/model/pendulum.cc src/model/coupled_model.cc PROPERTIES COMPILE_OPTIONS
    "--param=inline-unit-growth=400;--param=large-function-growth=1000;--param=max-inline-insns-single=2000")
endif()

add_subdirectory(ocp)

add_library(scara
  src/plant/sensors.cc
  src/plant/plant.cc
  src/plant/open_loop.cc
  src/io/csv.cc
  src/hw/simulated_robot.cc
  src/hw/robot_link.cc
  src/hw/link_faults.cc
  src/hw/robot_side.cc
  src/hw/udp_robot.cc
  src/hw/udp_socket.cc
  src/estimation/estimator.cc
  src/estimation/savitzky_golay.cc
  src/control/dynamic_compensation.cc
  src/control/lqr_controller.cc
  src/control/supervisor.cc
  src/control/plan_follower.cc
  src/control/mpc_controller.cc
  src/runtime/closed_loop.cc
  src/ident/compensation_experiment.cc
  src/runtime/experiments.cc
  src/runtime/realtime.cc
  src/runtime/robot_run.cc
  src/runtime/robot_server.cc
  src/ident/polygon_fit.cc
  src/ident/inertia_identification.cc
  src/ident/arm_session.cc
  src/ident/friction_measurement.cc
  src/ident/friction_identification.cc
  src/experiment/child_process.cc
  src/experiment/campaign.cc
  src/report/json.cc
  ${CMAKE_CURRENT_BINARY_DIR}/generated/revision.cc
)
add_library(scara::scara ALIAS scara)
# The source revision, rewritten at every build when it changes (cmake/write_revision.cmake).
add_custom_target(scara_revision
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/generated/revision.cc
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/generated/revision.cc -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/write_revision.cmake
  COMMENT "Source revision")
add_dependencies(scara scara_revision)
target_include_directories(scara PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# nlohmann::ordered_json in report/json.h, the results' serialisation.
target_link_libraries(scara PUBLIC scara::ocp scara::base nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB)

# --- command line ------------------------------------------------------------------------------------
add_executable(scara-balance src/cli/main.cc src/cli/simulate_command.cc src/cli/run_command.cc
  src/cli/experiment_command.cc src/cli/campaign_command.cc
  src/cli/identify_command.cc src/cli/options.cc src/cli/plots.cc src/cli/robot_command.cc)
target_link_libraries(scara-balance PRIVATE scara scara_ipopt_timers CLI11::CLI11 ${SCARA_ALLOCATOR_LIBRARIES})
# The command line parses options and calls the library; CLI11 2.1 is header-only and compiles to about 5 s
# of code per translation unit at -O3 and 15 s under the sanitizers at -O2, 3.7 and 5 s at -O1 and -O0.
target_compile_options(scara-balance PRIVATE $<IF:$<BOOL:${SCARA_SANITIZE}>,-O0,-O1>)
# Where --plots finds the plotting scripts (the installed copy is under share/scara/scripts).
target_compile_definitions(scara-balance PRIVATE
  SCARA_SCRIPTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scripts")

# --- install as a CMake package ----------------------------------------------------------------------
include(CMakePackageConfigHelpers)
install(TARGETS scara_base scara_ocp scara scara-balance EXPORT scaraTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/scara ocp/include/scara DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT scaraTargets NAMESPACE scara:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/scara)
configure_package_config_file(cmake/scaraConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/scaraConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/scara)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/scaraConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/scaraConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/scaraConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/scara)
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/scara/config)
install(FILES scripts/plot_friction.py scripts/plot_inertia.py scripts/plot_compensation.py scripts/experiment_report.py
  DESTINATION ${CMAKE_INSTALL_DATADIR}/scara/scripts)

if(SCARA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SCARA_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
