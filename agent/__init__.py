"""The Cornershot agent: the loop that plays a round (connect, see, plan, shoot, record)."""
