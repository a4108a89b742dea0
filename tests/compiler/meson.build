# compiler tests are added here.
