"""Stochastic spring-failure model of Geng & Behringer section IV."""
