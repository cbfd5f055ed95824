"""The paper's method: the structure of a DH table, plans of basic problems, and the classifier."""
