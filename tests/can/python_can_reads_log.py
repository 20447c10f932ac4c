#!/usr/bin/python3
"""Reads a candump log with python-can (Debian's python3-can) and prints one line per message:
"<timestamp with 6 decimals> <channel> <id hex> <ext 0|1> <rtr 0|1> <dlc> <data hex>".
Used by can_unit_tests (CandumpLog.PythonCanReadsTheBenchLog) to check the bench's can.log format."""
import sys

import can

for msg in can.CanutilsLogReader(sys.argv[1]):
    print(f"{msg.timestamp:.6f} {msg.channel} {msg.arbitration_id:X} {int(msg.is_extended_id)} "
          f"{int(msg.is_remote_frame)} {msg.dlc} {bytes(msg.data).hex().upper()}")
