"""The orchestrator: plan a scenario, summarise it, write, read and verify run directories."""
