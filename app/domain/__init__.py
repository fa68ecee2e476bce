"""Domain types shared by every stage: fleet, tasks, semantic map, plans, events. No I/O."""
