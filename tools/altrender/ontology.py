"""The one place that knows which label means what for planning."""
CLASSES = {
    "occupied": ["building", "roof", "wall", "pillar", "rack", "table", "tree", "solar_panel",
                 "vehicle", "debris", "damaged_structure", "shed", "fence", "container",
                 "tank", "boat"],
    "no_fly": ["fire", "smoke"],
    "uncertain": ["person", "box", "animal"],
    "free": ["road", "water", "crop_field", "vegetation", "bridge", "landing_pad", "floor",
             "parking_lot", "grass", "soil", "pier"],
}
PLANNING = {lab: k for k, labs in CLASSES.items() for lab in labs}
OBSTACLE = ("occupied", "no_fly")
BLOCKING = ("occupied", "no_fly", "uncertain")   # kept off landing pads while laying out


def planning_of(label):
    return PLANNING.get(label, "free") if label else "free"
