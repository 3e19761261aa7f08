add_executable(vct vct/main.cpp vct/commands.cpp vct/bench.cpp)
target_link_libraries(vct PRIVATE vct_lib CLI11::CLI11 nlohmann_json::nlohmann_json)
