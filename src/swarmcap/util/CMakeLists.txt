swarmcap_module(util LIBS fmt::fmt)
