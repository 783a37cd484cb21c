"""hid.reports"""
