"""hid.simulation"""
