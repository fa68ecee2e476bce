"""Mission understanding: interpreters (rules, LLM), capability inference, grounding, mission graph."""
