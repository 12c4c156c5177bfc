# sim_server
