swarmcap_module(optim DEPS body geometry util LIBS OpenMP::OpenMP_CXX)
