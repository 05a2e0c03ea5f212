find_package(benchmark REQUIRED)
add_executable(model_benchmark model_benchmark.cc)
target_link_libraries(model_benchmark PRIVATE scara benchmark::benchmark)
target_compile_definitions(model_benchmark PRIVATE SCARA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
