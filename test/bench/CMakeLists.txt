# Owned by the room that builds here; filled in by its issue.
