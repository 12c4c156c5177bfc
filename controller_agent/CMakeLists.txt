# controller_agent
