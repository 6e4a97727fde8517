swarmcap_module(geometry DEPS util LIBS Eigen3::Eigen)
