"""Recordings: MCAP format, writer, readers, CDR layouts, columns, recovery, replay (pure)."""
