# The tests build their fixtures with the synthesiser and the oracle fit
# (modules above this one; tests are not part of the layering).
swarmcap_module(likelihood DEPS io body camera geometry util
                TEST_LIBS swarmcap_synth swarmcap_track)
