# filled in by the firmware_demo work
