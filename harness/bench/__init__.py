"""Speed against accuracy (bench), and where methods break (stability)."""
