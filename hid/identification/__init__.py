"""hid.identification"""
