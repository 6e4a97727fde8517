# Smoothing of tracked poses over time: above likelihood (FrameObservations),
# body and camera; below track. Ceres is private: no public header of the
# module includes it. The tests build their fixtures with the synthesiser
# and the marker fit (modules beside it).
swarmcap_module(smooth DEPS likelihood io body camera geometry util
                LIBS nlohmann_json::nlohmann_json
                TEST_LIBS swarmcap_synth swarmcap_optim)
target_link_libraries(swarmcap_smooth PRIVATE Ceres::ceres)
