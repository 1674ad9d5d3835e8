"""Lets pip install this test package without the wheel package (setup.py develop)."""

from setuptools import setup

setup()
