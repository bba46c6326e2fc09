# navmap_add_tool(NAME LIBRARY): the tool NAME from NAME/main.cpp, linked with LIBRARY
# (navmap::navmap, or navmap::asio for the live tools) and the warnings, with apps/ on its include
# path (common/), installed in bin/.
function(navmap_add_tool name library)
  add_executable(${name} ${name}/main.cpp)
  target_link_libraries(${name} PRIVATE ${library} navmap_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

navmap_add_tool(navmap_segment navmap::navmap)
navmap_add_tool(navmap_replay navmap::navmap)
navmap_add_tool(navmap_eval navmap::navmap)
navmap_add_tool(navmap_scanner_emulator navmap::asio)
navmap_add_tool(navmap_live navmap::asio)
