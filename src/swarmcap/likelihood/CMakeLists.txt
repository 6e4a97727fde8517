# The tests build their fixtures with the synthesiser and the marker fit
# (modules beside and below this one; tests are not part of the layering).
swarmcap_module(likelihood DEPS io body camera geometry util
                TEST_LIBS swarmcap_synth swarmcap_optim)
