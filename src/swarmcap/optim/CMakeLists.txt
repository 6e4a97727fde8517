swarmcap_module(optim DEPS body geometry util)
