# The synthetic session generator (bodies, motions, the dataset's objects, sensors with their
# noise) and props for body-only captures built from those objects. Its headers speak replay's
# types (Session, BvhImporter) and the core ones; its sources include only nlohmann-json besides.
bisector_folder_library(synth bisector::replay)
# nlohmann-json writes the dataset's manifest.json (dataset.cpp).
target_link_libraries(bisector_synth PRIVATE nlohmann_json::nlohmann_json)
