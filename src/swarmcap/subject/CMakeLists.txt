# Subject calibration (bone lengths and marker offsets from a labelled
# recording): above io (C3D, marker sets) and body; Ceres is private.
swarmcap_module(subject DEPS io body geometry util
                LIBS nlohmann_json::nlohmann_json)
target_link_libraries(swarmcap_subject PRIVATE Ceres::ceres)
