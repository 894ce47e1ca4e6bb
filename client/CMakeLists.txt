add_executable(dot3_cli main.cpp commands.cpp batch_names.cpp inputs.cpp http_client.cpp)
set_target_properties(dot3_cli PROPERTIES OUTPUT_NAME dot3)
target_link_libraries(dot3_cli PRIVATE dot3 dot3_asset_id Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
