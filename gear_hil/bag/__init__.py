"""Recordings: MCAP file format, definitions, QoS, writer, readers, CDR, columns, recovery, replay."""
