swarmcap_module(optim DEPS body geometry util LIBS OpenMP::OpenMP_CXX)

# The pagmo2 peers (optim/pagmo/): part of the optim library when enabled,
# so that MakeOptimizer() knows "pagmo-pso" and "pagmo-cmaes".
if(SWARMCAP_WITH_PAGMO)
  target_sources(swarmcap_optim PRIVATE pagmo/pagmo_peers.cc)
  target_link_libraries(swarmcap_optim PRIVATE Pagmo::pagmo)
  target_compile_definitions(swarmcap_optim PRIVATE SWARMCAP_HAVE_PAGMO=1)
  swarmcap_add_test(optim_pagmo_peers_test SRCS pagmo/pagmo_peers_test.cc DEPS optim)
endif()
