# viz: pictures of what the pipeline and recognizer compute (session renders, the IBS of a
# frame, the evaluation plots) and the PLY/JSON writers. Cairo only in src/canvas_cairo.cpp;
# without it (BISECTOR_WITH_CAIRO=OFF) src/canvas_none.cpp stands in and drawing is an error.
bisector_folder_library(viz bisector::recognizer)
target_link_libraries(bisector_viz PRIVATE nlohmann_json::nlohmann_json)
if(BISECTOR_WITH_CAIRO)
  set_source_files_properties(src/canvas_none.cpp PROPERTIES HEADER_FILE_ONLY ON)
  target_link_libraries(bisector_viz PRIVATE PkgConfig::CAIRO)
else()
  set_source_files_properties(src/canvas_cairo.cpp PROPERTIES HEADER_FILE_ONLY ON)
endif()
