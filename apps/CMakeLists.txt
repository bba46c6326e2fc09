add_executable(navmap_segment navmap_segment/main.cpp)
target_link_libraries(navmap_segment PRIVATE navmap::navmap navmap_warnings)
install(TARGETS navmap_segment RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
