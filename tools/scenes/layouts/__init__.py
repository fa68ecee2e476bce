"""One module per committed scenario; each exposes ``scene() -> SceneDef``."""

SCENE_NAMES = ("agriculture", "earthquake_office", "warehouse", "small_city", "fire_outbreak", "indoor_arena")
