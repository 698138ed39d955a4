"""The object search: the order of the rooms, the object told from the saved map, the skill."""
