# .pre-commit-config.yaml in your repository: refuse a commit whose generated shaders are not what
# `lutao build` gives from the sources being committed (lutao installed in the environment).
repos:
  - repo: local
    hooks:
      - id: lutao-drift
        name: lutao build --check
        entry: lutao build --check --src shaders --out generated
        language: system
        pass_filenames: false
        files: ^(shaders|generated)/
