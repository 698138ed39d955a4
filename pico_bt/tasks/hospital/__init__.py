"""The hospital: rooms and doors, their monitoring, the skills, the object search, the saved map."""
