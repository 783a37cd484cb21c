"""hid.design"""
