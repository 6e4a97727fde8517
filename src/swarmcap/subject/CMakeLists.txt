# Subject calibration (bone lengths and marker offsets from a labelled
# recording): above io (C3D, marker sets) and body; Ceres is private.
# Its tests score labellings with eval's label score (eval/label_score.h).
swarmcap_module(subject DEPS io body geometry util
                LIBS nlohmann_json::nlohmann_json TEST_LIBS swarmcap_eval)
target_link_libraries(swarmcap_subject PRIVATE Ceres::ceres)
