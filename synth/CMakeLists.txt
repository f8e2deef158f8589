# The synthetic session generator (bodies, motions, the dataset's objects, sensors with their
# noise) and props for body-only captures built from those objects. Its headers speak replay's
# types (Session, BvhImporter) and the core ones; its sources include nothing else.
bisector_folder_library(synth bisector::replay)
