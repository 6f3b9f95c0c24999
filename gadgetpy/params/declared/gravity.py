"""Parameters of the gravity module (declared by the gravity issue)."""
