add_executable(dot3_cli main.cpp)
set_target_properties(dot3_cli PROPERTIES OUTPUT_NAME dot3)
target_link_libraries(dot3_cli PRIVATE dot3)
