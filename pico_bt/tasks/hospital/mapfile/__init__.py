"""The saved map: ``HospitalRoom.json`` written, read back into a second program, drawn."""
