# A self-referencing alias (issue 12): must be rejected, not recursed into forever.
a: &a [*a]
