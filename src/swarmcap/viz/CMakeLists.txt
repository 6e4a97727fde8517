# Pictures of a tracking result (OpenCV imgproc + imgcodecs); built only with
# -DSWARMCAP_WITH_OPENCV=ON. The public definition tells the command line
# that the `render` verb is available.
swarmcap_module(viz DEPS eval io body camera util
                LIBS opencv_core opencv_imgproc opencv_imgcodecs fmt::fmt nlohmann_json::nlohmann_json
                TEST_LIBS swarmcap_synth)
target_compile_definitions(swarmcap_viz PUBLIC SWARMCAP_WITH_OPENCV=1)
