"""The physical world (thesis §3.2, §4.2, §5.1.5): a pymunk arm, hand and objects. Knows no brains."""
